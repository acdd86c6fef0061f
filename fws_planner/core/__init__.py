"""The maths core: intervals, kinematics, statics, the robot interface and models, margin,
cell tests, the 2^n-tree and body-space maps. Imports nothing above it."""
