"""biped_slip.viz.meshcat."""
