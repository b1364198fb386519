"""Bringup of esc-ros: see share/esc_bringup (params/, config/)."""
