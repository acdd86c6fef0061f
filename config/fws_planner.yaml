# Parameters of the planner node (fws_planner) and the mock climber (fws_mock_climber).
# Both load this file by default; pass your own with --ros-args --params-file FILE (it wins).
# Units: N, m, N m, rad, s.

# The robot, shared by both nodes (the source paper's Table 1 climber).
/**:
  ros__parameters:
    robot:
      W: 37.81
      a: 0.152
      b: 0.152
      L: 0.304
      mu_left: 0.8
      mu_right: 0.8
      tau_max: [5.74, 5.74, 5.74]
      tau_min: [-5.74, -5.74, -5.74]
      # the robot's world: solid walls (knees and body stay in the gap), links as capsules
      # of link_radius (m), the two limbs in one plane or not; obstacles: ~/obstacles
      solid_walls: true
      link_radius: 0.0
      limbs_share_plane: false
    limbs: [limb1, limb2, limb3]
    pose: 1
    left_elbow: down

fws_planner:
  ros__parameters:
    depth: 8
    test: default
    weight: margin
    alpha: 5.0
    spacing: 0.05
    wall_tolerance: 0.005
    plane_tolerance: 0.005    # |y| of a contact, hold, goal or start in world (m)
    loop_tolerance: 0.002
    build_timeout: 10.0
    map_resolution: 0.005
    verify_samples: 32
    body_speed: 0.05
    joint_speed: 0.5
    transfer_duration: 1.0
    trajectory_effort: false  # true: planned torques as effort (effort-interface controllers)
    autostart: true           # false: a lifecycle manager drives ~/change_state
    diagnostics_period: 1.0
    # a stance is left when a contact moves more than stance_tolerance + stance_hysteresis
    # (m) from the held one; a reading within stance_tolerance of a recently held stance
    # returns to it (sensor noise builds no new FW); loads likewise (N, N m)
    stance_tolerance: 0.001
    stance_hysteresis: 0.0005
    load_tolerance_force: 0.5
    load_tolerance_moment: 0.05
    cache:
      capacity: 16
      directory: ~/.cache/fws_planner
      max_files: 256          # disk files kept (least recently used removed past it)
      max_bytes: 1073741824   # bytes kept on disk (1 GiB)
      max_file_bytes: 268435456  # a file that would decompress past this is ignored
      memo_bytes: 33554432       # climb data kept beside the FWs (bytes, least recently used first out)
    climb:
      depth: 0              # 0: the same depth as above
      foothold_spacing: 0.05
      resolution: 0.01
      min_margin: 0.5
      max_rise: 5.0         # m: the highest a ~/plan_climb goal may lie above the body

fws_mock_climber:
  ros__parameters:
    # The stance it starts in: limb1 on the left wall, limb2 on the right one, h = 0.
    stance:
      left_limb: limb1
      right_limb: limb2
      y_left: 0.0
      y_right: 0.0
    start_body: [0.20, 0.15]
    rate: 25.0
    stance_period: 1.0
    trajectory_topic: fws_planner/joint_trajectory   # relative: moves with -r __ns:=
