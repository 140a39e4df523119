from roscert.cli import main

raise SystemExit(main())
