"""mimicgen"""
