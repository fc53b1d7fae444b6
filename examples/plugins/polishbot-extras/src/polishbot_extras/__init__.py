"""polishbot-extras: a force controller and a supervisor limit added to polishbot by entry points."""
