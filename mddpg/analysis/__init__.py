"""Looking at results: rule surfaces, membership functions, force traces, learning curves."""
