"""Transit legs between base and survey points: the scenario section,
the TV-LQR transit controller, its report and the comparison of leg
kinds."""
