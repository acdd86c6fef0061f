# Source paper, Table 1: the climber being built (N, m, N m).
W: 37.81
a: 0.152
b: 0.152
L: 0.304
h: 0.0
mu_left: 0.8
mu_right: 0.8
tau_max: [5.74, 5.74, 5.74]
tau_min: [-5.74, -5.74, -5.74]
