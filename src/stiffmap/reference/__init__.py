"""NumPy reference of the algorithms: kinematics, IK, stiffness, loads. Imports nothing compiled."""
