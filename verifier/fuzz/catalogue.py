"""The fuzzing properties by name, and the requirements each traces to (no heavy imports:
the command line reads this at start-up)."""

PROPERTIES = ("perception", "escape-faster", "follow-slower", "no-collision")
REQUIREMENTS = {
    "perception": ("PERCEIVE", "FOLLOW", "CAUTIOUS", "RETREAT"),
    "escape-faster": ("RETREAT",),
    "follow-slower": ("FOLLOW", "CAUTIOUS"),
    "no-collision": ("RETREAT", "CAUTIOUS"),
}
