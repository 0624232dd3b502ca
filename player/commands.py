"""The player's commands are a CommandTable (protocol/command_table.py, shared with the world's station link)."""

from protocol.command_table import CommandTable

__all__ = ["CommandTable"]
