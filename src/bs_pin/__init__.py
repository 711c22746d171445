"""bs_pin: a ball-screw feed axis as a parametric multibody model."""
