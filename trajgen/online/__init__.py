"""Online generation: one control cycle at a time towards a target that may change every cycle."""

from trajgen.online.generator import OnlineGenerator, OnlineSample

__all__ = ["OnlineGenerator", "OnlineSample"]
