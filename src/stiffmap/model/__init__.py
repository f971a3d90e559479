"""What a robot is: DH rows, base, tool, limits, joint stiffness; robot files, URDF, presets."""
