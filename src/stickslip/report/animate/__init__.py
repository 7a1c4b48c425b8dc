"""The robot of a recorded closed-loop run drawn from above: geometry, re-play at the plant step, rendering."""
