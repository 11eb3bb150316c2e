# Deterministic fault scenarios on the short mission; each must end in its
# safe mode (see drake_quad.campaigns.fault_catalog.FAULTS). Run all with:
#   drake-quad montecarlo mc_faults --out out/mc_faults
description: fault scenarios (each deterministic, each ends in a safe mode)
kind: faults
mission: short
faults: []   # empty: all of FAULTS
workers: 2
noise_sigma_z: 0.14
wind:
  sinusoid: true
  dryden: {enabled: false}
