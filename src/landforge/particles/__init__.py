"""Particle systems (seed 001): emitters, particles, forces, collision, deposition and erosion."""
