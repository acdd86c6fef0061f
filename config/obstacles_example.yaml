# Two obstacles in the gap of Table 2 (walls 1 m apart, contacts at (0, 0) and (1, 0.2)):
# a ledge sticking 0.22 m out of the left wall, and a pipe (an octagon of radius 0.05 m)
# in the middle of the feasible region of pose 1. The example of `fws map/plan --obstacles`
# and of the demo (fw_table2_obstacles_body.png, plan_obstacles.png). Walls' frame: x from
# the left wall, y up (the heights of --holds), in m; each obstacle a simple polygon.
obstacles:
  - name: ledge
    points: [[0.0, 0.30], [0.22, 0.30], [0.22, 0.36], [0.0, 0.36]]
  - name: pipe
    points: [[0.766, 0.469], [0.739, 0.496], [0.701, 0.496], [0.674, 0.469],
             [0.674, 0.431], [0.701, 0.404], [0.739, 0.404], [0.766, 0.431]]
