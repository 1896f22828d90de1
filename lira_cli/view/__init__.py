"""Pictures of a task: a Foxglove view (an MCAP file, or live during a query) and a figure.

``content`` computes what is drawn, as arrays, from the task (and a scene);
``foxglove`` turns it into Foxglove messages with the Foxglove SDK (an
optional extra); ``plot`` draws the figure with matplotlib (another).
"""
