# Section 6.2: the roll and pitch references of 5 deg, tracked directly
# (position loop of Eq 4.44-4.45 off, so phi_r = theta_r = 5 deg reach the
# attitude loops), z = 5 m and yaw 5 deg from a 5 m hover; Plant A, Table 6.2
# gains (the claims check runs it with ADRC, Table 6.3, too). The vehicle
# accelerates sideways while tilted, so the run is short.
description: Roll and pitch 5 deg references (Section 6.2) tracked with the position loop off, Plant A
section: "6.2"
duration: 4.0
initial_state: {z: 5.0}
plant: {model: A}
controller: {type: backstepping, position_loop: false}
reference: {z: 5.0, phi_deg: 5.0, theta_deg: 5.0, psi_deg: 5.0}
figures: []
