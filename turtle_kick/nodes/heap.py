"""
The node's heap and Python's garbage collector: a full collection must not stall a callback.

Python's collector runs a full collection every so often, whatever a callback is doing; it
scans every tracked object, and a node's heap after its start (rclpy, numpy, scipy, the static
map and the planner's tables) makes that a pause of ~17 ms: 17 ticks of a 1 kHz planner. Standard
library only (the planner bench measures it without ROS).
"""
import gc


def freeze_heap() -> int:
    """
    Collect once, then keep every object alive now out of the collector's scans.

    ``gc.freeze`` moves them to a generation it never scans: a full collection of what the node
    makes later takes ~0.5 ms (``turtle-kick bench``, planner section). They are freed by their
    reference counts as before; only a reference cycle among them would stay. Returns how many
    objects are frozen.
    """
    gc.collect()
    gc.freeze()
    return gc.get_freeze_count()
