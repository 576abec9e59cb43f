"""Reference trajectories shipped for evaluation (CSV, header t,x,y,phi)."""
