#version 450
// Depth-only passes: no colour output.
void main() {}
