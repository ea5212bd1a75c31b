"""Derived physics of a device (numpy only): dressed spectrum, dispersive shift, the
transition frequencies the stages drive, AC Stark shifts, thermal occupations."""
