"""MCAP bags: scenarios, offline replay, reports (rosbags and mcap; no ROS)."""
