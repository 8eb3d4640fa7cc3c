"""QoS profiles of map_builder's ROS 2 topics (SPEC section 9)."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def latched_qos() -> QoSProfile:
    """What a ROS 1 latched topic is in ROS 2: reliable, transient local, keep the last 1.

    Nav2's map_server publishes /map so. A subscriber that joins after the publication receives
    the last message only if it asks for transient local durability too (this profile does).
    """
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
