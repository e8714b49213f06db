"""What happens: time-domain rides of the MuJoCo vehicle and batch campaigns."""
