"""The driver: speed cycles with feed-forward PI, pure-pursuit path following, routes."""
