from dpcopt.cli import main

raise SystemExit(main())
