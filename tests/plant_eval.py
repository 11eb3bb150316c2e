"""The quadrotor plant's derivatives at a fixed state and input, shared by
the plant tests (a helper module, no tests): Plant A and Plant B without
the ground contact, a context with the state set and U fixed, and the
time derivatives as a numpy vector."""

from drake_quad.plants import PlantConfig

CFG_A = PlantConfig(model="A", ground_contact=False)
CFG_B = PlantConfig(model="B", ground_contact=False)


def context_at(plant, x, U):
    """A default context of ``plant`` with state ``x`` and input 0 (U)
    fixed at ``U``."""
    context = plant.CreateDefaultContext()
    context.SetContinuousState(x)
    plant.get_input_port(0).FixValue(context, U)
    return context


def xdot(plant, context):
    """The plant's time derivatives at ``context``."""
    return plant.EvalTimeDerivatives(context).CopyToVector()
