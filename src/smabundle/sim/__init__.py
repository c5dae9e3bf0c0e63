"""smabundle.sim"""
