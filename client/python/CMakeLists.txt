# client/python
