"""biped_slip.robot."""
