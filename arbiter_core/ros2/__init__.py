"""ROS 2 messages in and out through MCAP (extra ``ros2``)."""
