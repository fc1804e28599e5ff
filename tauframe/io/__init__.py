"""What a run writes and reads: run directories, ROS 2 bags, videos, recording files."""
