"""Finite elements and body kernels: each written for ONE element and vmapped over all."""
