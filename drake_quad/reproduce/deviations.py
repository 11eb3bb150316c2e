"""The modelling choices the report's verdicts rest on where the thesis
leaves a number open or the project departs from it, each with what it
changes (printed in the report's "Deviations" section)."""

from __future__ import annotations

# (thesis, the project's choice, which rows it changes and how).
DEVIATIONS = (
    ("Table 6.1 row 3 / Section 3.5.4: sensor noise of variance 0.14^2 m^2, "
     "no sample rate given",
     "each noise sample is held for 0.01 s (diagrams/adrc_landing.yaml "
     "noise.sampling_interval, the mission's sensor period)",
     "the hold sets the noise's bandwidth: the integral's spread sigma "
     "sqrt(h t) (Fig 6.50, 'landing_integrator_drift') and how much noise "
     "reaches the ESO ('landing_noise_not_amplified', the landings' "
     "bounces) scale with it"),
    ("Section 6.4.3: the landing that precedes the capsule's pick-up "
     "(Section 5.2.2: the vehicle lands to retrieve the capsule, so it "
     "flies without it)",
     "diagrams/adrc_landing.yaml flies Plant B with the capsule attached: "
     "m-bar = 2.0 kg, z_G 0.08 m (Table 6.5), not the 1.8 kg of the "
     "retrieval landing",
     "every 6.4.3 row (Figs 6.50-6.56): 11 % more weight for the same "
     "Table 6.4 gains and b0 = G cos(phi) cos(theta) / m"),
    ("Section 6.4.3: the landing starts in hover at 5 m; the thesis does "
     "not give the ESO's starting estimate",
     "two flights: as written (F^ = 0, the scenario's default: the vehicle "
     "free-falls until the estimate catches up) and as the thesis "
     "describes it (F^ = -g, the hover it starts in)",
     "every 6.4.3 row is judged on both (the 'variant' column); the "
     "figures show both side by side"),
    ("Section 6.4.3 / Fig 6.51: the landing 'in the presence of ground "
     "effect' without the controller's compensation",
     "the same controller with b0 = cos(phi) cos(theta) / m (its model's "
     "ground effect capped at 1 + 1e-9: G = 1 in b0 only; the plant keeps "
     "Eq 3.25)",
     "'landing_bounce_ground_effect'"),
    ("Table 6.1: I_xx = 0.018, I_yy = 0.008 kg m^2; Section 6.4.1: a5 = "
     "(I_xx - I_yy)/I_zz = 0",
     "Table 6.1's inertia (a5 = 0.286); the a5 = 0 case is flown beside it "
     "with I_yy = I_xx",
     "'adrc_yaw_zero' (partly: the reason holds, the table's numbers do "
     "not)"),
    ("Section 6.6: 'little model knowledge' is not quantified",
     "the plant 25 % heavier and with 25 % more inertia than the model both "
     "controllers are built with (the 0.4 kg of arm and capsule unknown)",
     "'bs_needs_model', 'adrc_little_model'"),
)


def deviations_markdown() -> str:
    lines = ["| thesis | the project's choice | rows it changes |",
             "|---|---|---|"]
    for thesis, choice, effect in DEVIATIONS:
        lines.append(f"| {thesis} | {choice} | {effect} |")
    return "\n".join(lines)
