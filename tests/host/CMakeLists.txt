dpga_add_subdirs(util nn sim data tracker diffusion policy quant eval cli)
