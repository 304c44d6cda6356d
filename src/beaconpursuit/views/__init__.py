"""What people look at: plots (matplotlib is imported only here)."""
