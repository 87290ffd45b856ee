"""shepherd_bag: MCAP recording, replay and offline analysis."""
