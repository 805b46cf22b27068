dpga_add_subdirs(util nn sim data diffusion policy quant eval cli)
