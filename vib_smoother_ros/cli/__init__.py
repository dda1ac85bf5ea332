"""The ``vib-smoother`` command line (no ROS): design, sensitivity, filter, simulate."""
