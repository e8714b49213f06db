"""What it means: amplitude fits, PSDs, third-octave RMS, lift-off, comparison, reports."""
