"""The hostile-input catalogue: named cases, each a user's mistake or an attacker's file."""
