# client/conformance
