"""smabundle.experiments"""
