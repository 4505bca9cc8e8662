"""quadgsl.control"""
