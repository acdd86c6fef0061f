# Source paper, Table 3: the gait example (N, m, N m). The paper's table is garbled
# for the torque limits; this reading (+-300 N m at joint 2) is ours, see the design note.
W: 300.0
a: 0.5
b: 0.5
L: 1.0
h: 0.4
mu_left: 0.8
mu_right: 0.8
tau_max: [200.0, 300.0, 200.0]
tau_min: [-200.0, -300.0, -200.0]
