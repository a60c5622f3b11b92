"""Programs: the controller-neutral program and one dialect per controller language."""
