"""Thin command lines behind `symgrasp SUBCOMMAND`: parse arguments, call a library, print."""
