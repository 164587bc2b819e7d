# client/view
