"""biped_slip.verification."""
