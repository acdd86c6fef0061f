# Source paper, Table 2: the planning example (N, m, N m).
W: 300.0
a: 0.5
b: 0.5
L: 1.0
h: 0.2
mu_left: 0.5
mu_right: 0.5
tau_max: [200.0, 200.0, 200.0]
tau_min: [-200.0, -200.0, -200.0]
