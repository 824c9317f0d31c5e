"""Vehicle: parameters, tank mass properties, rotors and mixer, rigid-body dynamics."""
