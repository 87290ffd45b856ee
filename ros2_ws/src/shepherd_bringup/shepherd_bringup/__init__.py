"""shepherd_bringup: the main-job launcher and the ROS/evaluator agreement check."""
