"""One router per concern of the console API."""
