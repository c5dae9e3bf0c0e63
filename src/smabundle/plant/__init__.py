"""smabundle.plant"""
