"""Device layer: Arm, Gripper, RGBDCamera and MobileBase interfaces (issue [SIM])."""
