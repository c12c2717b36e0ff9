"""magfil: elastic filaments driven by magnetic torques in viscous fluid."""
