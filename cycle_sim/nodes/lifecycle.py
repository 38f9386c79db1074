"""Node spinning and shutdown shared by every node's main(): no imports of other nodes,
so any of them can use it."""
from typing import Any


def teardown(node: Any, executor: Any) -> None:
    """Shut the executor down, destroy the node, shut rclpy down (each if there)."""
    import rclpy

    if executor is not None:
        executor.shutdown()
    if node is not None:
        node.destroy_node()
    rclpy.try_shutdown()


def spin_for(executor: Any, seconds: float) -> None:
    """Serve callbacks for ``seconds`` in one executor call: per event this
    costs less than spin_once (about 3 us per event with the EventsExecutor,
    which matters at a 1 kHz exchange)."""
    from rclpy.task import Future

    executor.spin_until_future_complete(Future(), timeout_sec=seconds)
