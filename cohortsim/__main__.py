from cohortsim.cli import main

main()
