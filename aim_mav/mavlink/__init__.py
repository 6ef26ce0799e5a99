"""mavlink stage."""
