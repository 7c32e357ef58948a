"""chutesim"""
