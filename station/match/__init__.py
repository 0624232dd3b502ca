"""The officials of a match (issue 15): the 2006 rules, the GameController, the referee, the match runner.

They stand outside the world, as at a real game: they read the world's truth over its station link and act on
it through that link. The players hear only the GameController's packets (protocol/gamecontroller.py).
"""
