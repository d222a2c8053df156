"""Reference solutions, one module per exercise (same names as `rivernav.exercises`). Teachers: spoilers."""
