"""Kinematics and inverse dynamics written once, generic over the scalar type."""
