"""Skills of seed 004's tabletop: instructions in words, and what they ask of the robot."""
