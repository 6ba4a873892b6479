"""biped_slip.template."""
