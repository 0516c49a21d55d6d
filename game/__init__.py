"""The footvolley game: assembly of systems and data files, the rules, the CLI."""
