"""quadgsl.terrain"""
