from motionspec.cli.app import main

main()
