"""shepherd_sim."""
