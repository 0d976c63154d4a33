"""The local planners and what they share."""
