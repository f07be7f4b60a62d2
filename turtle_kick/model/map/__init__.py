"""The static map from robot inputs to the ball's initial state and its inverse (section IV)."""
