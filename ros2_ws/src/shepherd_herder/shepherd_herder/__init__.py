"""shepherd_herder."""
